"""Drive the robot by keyboard (the authors' keys and the arrow keys), publishing cmd_vel."""
