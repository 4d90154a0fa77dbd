"""Geometry on the ground: angles, geodesy (WGS84 <-> local ENU / UTM), polylines, waypoint files and track making."""
