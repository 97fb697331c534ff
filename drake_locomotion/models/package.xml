<?xml version="1.0"?>
<package format="2">
  <name>drake_locomotion_models</name>
  <version>0.1.0</version>
  <description>Robot models of drake_locomotion: a 40 kg quadruped of the paper's size.</description>
  <maintainer email="drake-locomotion@example.com">drake_locomotion developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
