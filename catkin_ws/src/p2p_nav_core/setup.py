from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=['p2p_nav_core'],
    package_dir={'': 'src'},
    # The authors' Fuzzy PID systems, the defaults of the fuzzy_pid controller.
    package_data={'p2p_nav_core': ['fis/*.fis']},
))
