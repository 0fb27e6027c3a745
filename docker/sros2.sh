#!/usr/bin/env bash
# Make the SROS2 keystore (generate_artifacts creates it if absent) of the uav-mpc stack: a keystore (identity and permissions CAs,
# governance) and one enclave per node, /uav_mpc/{sim,enemy,estimator,planner,recorder}, whose
# permissions are docker/sros2_policy.xml. Needs a ROS 2 install with sros2 (the ros:jazzy image);
# `uav-mpc launch --secure KEYSTORE` then runs every node in its enclave with
# ROS_SECURITY_ENABLE=true and ROS_SECURITY_STRATEGY=Enforce.
#
#   docker/sros2.sh /ws/keystore
set -euo pipefail
keystore=${1:?usage: docker/sros2.sh KEYSTORE}
here=$(cd "$(dirname "$0")" && pwd)
ros2 security generate_artifacts -k "$keystore" -p "$here/sros2_policy.xml"
for node in sim enemy estimator planner recorder; do
  test -f "$keystore/enclaves/uav_mpc/$node/permissions.p7s" \
    || { echo "sros2.sh: enclave /uav_mpc/$node was not made" >&2; exit 1; }
done
echo "keystore $keystore: enclaves /uav_mpc/{sim,enemy,estimator,planner,recorder}"
