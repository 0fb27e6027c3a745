# The ROS 2 stack on the official ROS 2 Jazzy image (Ubuntu 24.04, Python 3.12): colcon builds the
# interface package, the contract, the three node packages and the bring-up, pip installs the
# core library, and the container flies thesis-7.1 with the minmax planner through
# `uav-mpc launch --secure` (what `make run` does, with SROS2: a keystore made at build time,
# one enclave per node, Enforce).
#
#   docker build -f docker/Dockerfile -t uav-mpc .          # from the repository root
#   docker run --rm -v "$PWD/runs:/ws/src/uav_mpc/runs" uav-mpc
#
# NOT BUILT OR RUN on the development machines (they have no Docker engine): see docker/README.md.
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

# Messages and tools the nodes use beyond ros-base; numpy/scipy/matplotlib from apt (numpy 1.26,
# the version the ROS message extensions are built against).
RUN apt-get update && apt-get install -y --no-install-recommends \
      python3-pip python3-numpy python3-scipy python3-matplotlib python3-yaml \
      ros-jazzy-nav-msgs ros-jazzy-visualization-msgs ros-jazzy-diagnostic-msgs ros-jazzy-std-srvs \
      ros-jazzy-rosgraph-msgs ros-jazzy-launch-ros ros-jazzy-ros2launch ros-jazzy-sros2 \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /ws/src/uav_mpc
COPY . .

# The core library and the recorder's readers/writers from the package index, keeping apt's numpy.
RUN echo "numpy<2" > /tmp/constraints.txt \
    && pip3 install --break-system-packages --no-cache-dir -c /tmp/constraints.txt \
         cvxpy clarabel daqp filterpy tqdm threadpoolctl dask distributed jsbsim mcap mcap-ros2-support \
         rosbags \
    && pip3 install --break-system-packages --no-cache-dir --no-deps .

# uav_mpc_msgs (ament_cmake), the contract uav_mpc_ros, sim_pkg, enemy_pkg, planner_pkg and the
# bring-up uav_mpc_bringup (ament_python; its entry point registers `uav-mpc launch`).
WORKDIR /ws
RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --base-paths src/uav_mpc/msgs src/uav_mpc/uav_mpc_ros src/uav_mpc/sim_pkg \
         src/uav_mpc/enemy_pkg src/uav_mpc/planner_pkg src/uav_mpc/uav_mpc_bringup

# SROS2: keystore and the enclaves /uav_mpc/{sim,enemy,estimator,planner,recorder} with the
# permissions of docker/sros2_policy.xml (a demonstration keystore inside the image: for a real
# vehicle make it outside, keep the CA keys off the vehicle and mount it).
RUN source /ws/install/setup.bash && src/uav_mpc/docker/sros2.sh /ws/keystore

WORKDIR /ws/src/uav_mpc
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
ENTRYPOINT ["/bin/bash", "-c", "source /ws/install/setup.bash && exec \"$@\"", "--"]
CMD ["uav-mpc", "launch", "scenarios/thesis-7.1.yaml", "--mode", "minmax", "--record", "runs/thesis-7.1-minmax", \
     "--secure", "/ws/keystore"]
