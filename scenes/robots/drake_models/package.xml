<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format2.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="2">
  <name>drake_models</name>
  <version>0.0.0</version>
  <description>
    Sample models for Drake; see https://drake.mit.edu/.
  </description>
  <maintainer email="drake-users@mit.edu">Drake Users</maintainer>
  <license>Various</license>
</package>
