from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=["rats_youbot", "rats_youbot.ros_io"],
    package_dir={"": "src"},
))
