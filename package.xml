<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swarm_nav</name>
  <version>0.1.0</version>
  <description>
    Cardinality-constrained communication-assisted navigation for sparse robot swarms: one rclpy
    node per robot, a pymunk world node with an infrared range-and-bearing medium, an experiment
    orchestrator that records rosbag2-compatible MCAP bags, and analysis tools.
  </description>
  <maintainer email="maintainers@swarm-nav.example.org">swarm_nav maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every package swarm_nav imports at run time (the nodes, the orchestrator, the tools).
       Keys are rosdep keys (ros/rosdistro rosdep/python.yaml, checked at its commit 8468e88 of
       2026-08-22); the versions CI tests are the pinned ones in .ci/requirements.txt. -->
  <depend>rclpy</depend>
  <depend>swarm_nav_msgs</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>rcl_interfaces</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <exec_depend>ament_index_python</exec_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pydantic 2 is needed (ConfigDict, field_validator); an older distribution package is
       not enough. -->
  <exec_depend>python3-pydantic</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- foxglove-sdk (the live bridge, swarm_nav/nodes/foxglove_bridge_node.py) has no rosdep
       key: it comes from PyPI, pinned in .ci/requirements.txt. -->
  <!-- mcap_ros2 (analysis/metrics.py): a pip key; pip installs its requirement `mcap` (the
       MCAP reader and writer, record/) with it, for which rosdep has no key of its own. -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- pymunk (the world's physics) has no rosdep key, neither a system package nor a pip one
       (there is no python3-pymunk-pip), so it is not declared: a key rosdep cannot resolve
       makes `rosdep install` fail for the whole workspace. Install it from PyPI (README).
       Nor have dask and distributed (cluster sweeps only, imported when one is asked for). -->
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
