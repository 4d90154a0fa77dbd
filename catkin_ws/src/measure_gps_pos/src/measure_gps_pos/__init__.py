"""Log every GPS fix to a file in the authors' field-log format (lat,lon[,stamp] per line)."""
