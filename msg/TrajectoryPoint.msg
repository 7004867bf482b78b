# One sample of a planned (or predicted) trajectory in the map frame.
float64 t          # time of the sample relative to the enclosing header.stamp [s]
float64 x          # position [m]
float64 y          # position [m]
float64 theta      # heading, counter-clockwise from x [rad]
float64 v_right    # right wheel speed [m/s] (0 when unknown, e.g. for people)
float64 v_left     # left wheel speed [m/s]
