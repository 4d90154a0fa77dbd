"""Hardware encodings: the LTC1661 DAC frames motor_driver writes."""
