from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=["rats_msgs"],
    package_dir={"": "src"},
    package_data={"rats_msgs": ["envelope.schema.json"]},
))
