"""A Cyclone DDS peer that counts /capsule/odom messages for a while and prints the count (one line).

Run by test_discovery_veth.py inside a private network namespace; Cyclone's configuration comes from
CYCLONEDDS_URI exactly as the test sets it (the point is to mimic a given ROS 2 user's settings).

    python discovery_peer.py DOMAIN_ID SECONDS
"""

import sys
import time

from cyclone_types import Odometry  # noqa: E402  (sets CYCLONEDDS_URI only if unset)
from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

RELIABLE = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)), Policy.History.KeepLast(10), Policy.Durability.Volatile)


def main() -> None:
    domain_id, seconds = int(sys.argv[1]), float(sys.argv[2])
    dp = DomainParticipant(domain_id)
    reader = DataReader(dp, Topic(dp, "rt/capsule/odom", Odometry, qos=RELIABLE), qos=RELIABLE)
    count = 0
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        count += len(reader.take(N=100))
        time.sleep(0.02)
    print(count, flush=True)


if __name__ == "__main__":
    main()
