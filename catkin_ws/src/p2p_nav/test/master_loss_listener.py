#!/usr/bin/env python3
"""Helper of rt_master_loss.py (not a test): prints every steering_topic message and every
motor_driver/output message with its wall receipt time, one line each, to stdout:

    steering <time.time()> <left> <right>
    output <time.time()> <dac_left> <dac_right> <safe 0|1>

It keeps its connections when the master dies (TCPROS needs no master once connected) and
runs until it is killed.
"""
import sys
import threading
import time

import rospy
from std_msgs.msg import Int16MultiArray

from motor_driver.msg import MotorOutput

_lock = threading.Lock()


def say(line):
    with _lock:
        sys.stdout.write(line + '\n')
        sys.stdout.flush()


def on_steering(msg):
    say(f'steering {time.time():.6f} ' + ' '.join(str(v) for v in msg.data))


def on_output(msg):
    say(f'output {time.time():.6f} {msg.dac_left} {msg.dac_right} {int(msg.safe)}')


def main():
    rospy.init_node('master_loss_listener')
    rospy.Subscriber('steering_topic', Int16MultiArray, on_steering, queue_size=100)
    rospy.Subscriber('motor_driver/output', MotorOutput, on_output, queue_size=100)
    say('ready')
    rospy.spin()


if __name__ == '__main__':
    main()
