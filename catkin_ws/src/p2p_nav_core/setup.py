from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=['p2p_nav_core', 'p2p_nav_core.geo', 'p2p_nav_core.nmea',
              'p2p_nav_core.estimation', 'p2p_nav_core.control', 'p2p_nav_core.hw',
              'p2p_nav_core.sim', 'p2p_nav_core.runs', 'p2p_nav_core.ntrip'],
    package_dir={'': 'src'},
    # The authors' Fuzzy PID systems, the defaults of the fuzzy_pid controller.
    package_data={'p2p_nav_core.control': ['fis/*.fis']},
))
