# One output written by motor_driver (published latched on ~output at every write:
# start, command, stop, watchdog, shutdown).
Header header       # stamp: ROS time of the write
uint16 dac_left     # LTC1661 DAC A code written (0..1023), left wheels
uint16 dac_right    # LTC1661 DAC B code written (0..1023), right wheels
bool safe           # true when both codes are 0 and all four stop lines are asserted
string[] pin_roles  # every GPIO role written (sorted), e.g. stop_front_left (CS not included)
uint8[] pin_levels  # their levels (0 = LOW, 1 = HIGH), same order as pin_roles
