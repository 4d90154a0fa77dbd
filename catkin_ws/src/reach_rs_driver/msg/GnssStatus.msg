# The receiver's own view of its fix, published on gnss_status beside fix (NavSatFix).
# NavSatFix keeps nmea_navsat_driver's mapping (RTK fixed and float both GBAS_FIX, so it
# stays a drop-in); this message keeps what that mapping loses.
Header header                 # stamp: that of the fix of the same epoch; frame_id: the antenna's
uint8 quality                 # GGA fix quality as sent: 0 invalid, 1 single, 2 DGPS, 3 PPS,
                              # 4 RTK fixed, 5 RTK float, 6 dead reckoning, 7 manual, 8 simulation
string fix_type               # none | single | dgps | rtk_fixed | rtk_float | dead_reckoning | other
uint8 satellites              # satellites used in the fix (GGA field 7)
float32 hdop                  # horizontal dilution of precision (GGA field 8); NaN when not sent
float32 age_of_corrections_s  # age of the differential corrections (GGA field 13) [s]; NaN when not sent

string FIX_NONE=none
string FIX_SINGLE=single
string FIX_DGPS=dgps
string FIX_RTK_FIXED=rtk_fixed
string FIX_RTK_FLOAT=rtk_float
string FIX_DEAD_RECKONING=dead_reckoning
string FIX_OTHER=other
