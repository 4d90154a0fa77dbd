"""Trajectory points for the controller: loads a waypoint file, publishes the reference path and serves point (point_creator/GetPoint) with the tracking errors of paper eq. 1."""
