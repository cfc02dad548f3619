<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swarm_nav_example_plugin</name>
  <version>0.1.0</version>
  <description>
    An example swarm_nav algorithm plugin: gradient_follower, whose D steers each tick toward
    the heard robot reporting the least distance to T (no memory, no freshness rule).
  </description>
  <maintainer email="maintainers@swarm-nav.example.org">swarm_nav maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>swarm_nav</exec_depend>
  <exec_depend>python3-pydantic</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
