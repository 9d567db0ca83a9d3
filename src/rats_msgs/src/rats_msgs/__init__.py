"""rats_msgs: the RATS action and services, the error-code table and the envelope schema.

The generated ``rats_msgs.msg`` / ``rats_msgs.srv`` modules live in the devel space; catkin's
generated ``__init__`` joins them with this source package.
"""
from rats_msgs.error_codes import ErrorCode, describe  # noqa: F401
from rats_msgs.envelope import (ENVELOPE_SCHEMA_FILE, MAX_MESSAGE_BYTES, MAX_NESTING_DEPTH,  # noqa: F401
                                envelope_schema, nesting_depth_exceeds)
