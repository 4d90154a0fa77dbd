"""Path tracking: the one controller interface and its controllers, the trajectory points of
eq. 1 (point_creator) and the differential-drive kinematics (drive_controller).

The interface is re-exported here: ``from p2p_nav_core.control import make_controller``.
"""
from p2p_nav_core.control.base import (Command, ControlInput, Controller,  # noqa: F401
                                       available_controllers, controller_class,
                                       make_controller, register)
