"""RatsError: the one exception an action raises to fail with a RATS error code."""
from rats_msgs.error_codes import ErrorCode


class RatsError(Exception):
    """A failure with a RATS error code (``rats_msgs.error_codes.ErrorCode``) and a message.

    ``raise RatsError(ErrorCode.UNREACHABLE, "object 0.9 m away, reach 0.5 m")`` inside
    ``Action.execute`` ends the goal ABORTED with that code and message in the result header.
    ``params`` (optional) travel in the failed result's ``params``.
    """

    def __init__(self, code, message="", params=None):
        try:
            self.code = ErrorCode(int(code))
        except ValueError:
            self.code = int(code)
        self.message = str(message)
        self.params = dict(params or {})
        super().__init__("%s: %s" % (getattr(self.code, "name", self.code), self.message))
