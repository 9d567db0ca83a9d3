# One joint's controller state.
Header header
float64 set_point          # desired value
float64 process_value      # measured value
float64 process_value_dot  # its first time derivative
float64 error              # process_value - set_point
float64 time_step          # s between two controller updates
float64 command            # the controller's output
# PID gains
float64 p
float64 i
float64 d
float64 i_clamp
bool antiwindup
