#!/usr/bin/python3
"""Publishes malformed messages at a running `gvio ros` node (its integration test).

Usage: bad_inputs.py CAM0_TOPIC IMU_TOPIC LAST_STAMP_S
One of each: an image in an unsupported encoding, an image of the wrong size, an image
whose data is shorter than its header says, an IMU sample with NaN, and an IMU sample whose
stamp is 50 ms before LAST_STAMP_S (stamps going backwards). The node must log each and go on.
"""
import math
import sys
import time

import rospy
from sensor_msgs.msg import Image, Imu


def main():
    cam0, imu_topic, last = sys.argv[1], sys.argv[2], float(sys.argv[3])
    rospy.init_node("gvio_bad_inputs", anonymous=True, disable_signals=True)
    img_pub = rospy.Publisher(cam0, Image, queue_size=10)
    imu_pub = rospy.Publisher(imu_topic, Imu, queue_size=10)
    deadline = time.time() + 10.0
    while (img_pub.get_num_connections() == 0 or imu_pub.get_num_connections() == 0) and time.time() < deadline:
        time.sleep(0.05)
    if img_pub.get_num_connections() == 0 or imu_pub.get_num_connections() == 0:
        sys.exit("bad_inputs.py: the node did not subscribe to %s and %s" % (cam0, imu_topic))
    stamp = rospy.Time.from_sec(last + 0.5)

    def image(encoding, w, h, step, nbytes):
        m = Image()
        m.header.stamp = stamp
        m.encoding, m.width, m.height, m.step = encoding, w, h, step
        m.data = bytes(nbytes)
        return m

    img_pub.publish(image("yuv422", 752, 480, 752 * 2, 752 * 2 * 480))
    img_pub.publish(image("mono8", 320, 240, 320, 320 * 240))
    img_pub.publish(image("mono8", 752, 480, 752, 1000))
    nan = Imu()
    nan.header.stamp = stamp
    nan.angular_velocity.x = math.nan
    nan.linear_acceleration.z = 9.81
    imu_pub.publish(nan)
    back = Imu()
    back.header.stamp = rospy.Time.from_sec(last - 0.05)
    back.linear_acceleration.z = 9.81
    imu_pub.publish(back)
    time.sleep(1.0)  # let the messages go out before the connections close


if __name__ == "__main__":
    main()
