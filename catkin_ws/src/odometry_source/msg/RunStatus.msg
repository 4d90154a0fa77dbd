# odometry_source's run status, latched and published every 0.5 s: what the robot is
# doing, and how far along the track it is (scripts/watch_run prints it).
Header header
string state            # waiting | driving | stopped | complete
string reason           # why the command is zero; '' while driving
float64 station_m       # the estimate's distance along reference_path (m); NaN before it
float64 track_length_m  # the length of reference_path (m)
float64 fraction        # station_m / track_length_m, 0..1
float64 cross_track_m   # the estimate's signed distance from the track, left positive (m)
float64 speed_mps       # the estimated speed over ground (m/s)
float64 eta_s           # remaining length / the speed averaged over ~1 s (s); NaN standing
string fix_type         # none | single | SBAS | RTK float | RTK fixed | unknown
string controller       # the controller in use
