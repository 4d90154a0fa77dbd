"""NMEA 0183 as the Reach (and fake_robot) speak it: sentence writers (write) and the strict parser (parse)."""
