#!/usr/bin/python3
"""odometry_to_tum.py BAG TOPIC OUT.txt: the nav_msgs/Odometry of a recorded bag as a TUM
trajectory, up to the first stamp that goes back (a replay restarting). Prints the count of
poses and of those with a covariance (a positive diagonal)."""
import sys

import rosbag


def main():
    bag, topic, out = sys.argv[1:4]
    rows, last, with_cov = [], -1.0, 0
    with rosbag.Bag(bag) as b:
        for _, m, _ in b.read_messages(topics=[topic]):
            t = m.header.stamp.to_sec()
            if t <= last:
                break
            last = t
            with_cov += all(m.pose.covariance[7 * i] > 0 for i in range(6))
            p, q = m.pose.pose.position, m.pose.pose.orientation
            rows.append("%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f" % (t, p.x, p.y, p.z, q.x, q.y, q.z, q.w))
    with open(out, "w") as f:
        f.write("\n".join(rows) + "\n")
    print(len(rows), with_cov)


if __name__ == "__main__":
    main()
