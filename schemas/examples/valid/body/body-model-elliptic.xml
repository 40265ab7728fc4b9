<body:BodyModel xmlns:body="urn:hri:body:1" stamp="1797000100.5" seq="1204" source="fusion" frame="base" person="3" iterations="7" residual="0.021" lost="false" height="1.76">
  <part name="torso" confidence="0.95" support="3120" length="0.55" radius_top="0.17" radius_bottom="0.19" minor_top="0.1" minor_bottom="0.11">
    <pose><position x="2.1" y="0.2" z="1.45"/><orientation w="0" x="1" y="0" z="0"/></pose>
  </part>
  <part name="head" confidence="0.92" support="610" length="0.24" radius_top="0.085" radius_bottom="0.09">
    <pose><position x="2.1" y="0.2" z="1.52"/><orientation w="1" x="0" y="0" z="0"/></pose>
  </part>
  <part name="upper_arm_left" confidence="0.81" support="420" length="0.3" radius_top="0.05" radius_bottom="0.042">
    <pose><position x="2.1" y="0.0" z="1.43"/><orientation w="0" x="1" y="0" z="0"/></pose>
  </part>
  <part name="lower_arm_left" confidence="0.74" support="310" length="0.27" radius_top="0.04" radius_bottom="0.03">
    <pose><position x="2.1" y="0.0" z="1.13"/><orientation w="0" x="1" y="0" z="0"/></pose>
  </part>
  <part name="upper_arm_right" confidence="0.83" support="440" length="0.3" radius_top="0.05" radius_bottom="0.042">
    <pose><position x="2.1" y="0.4" z="1.43"/><orientation w="0" x="1" y="0" z="0"/></pose>
  </part>
  <part name="lower_arm_right" confidence="0.7" support="260" length="0.27" radius_top="0.04" radius_bottom="0.03">
    <pose><position x="2.1" y="0.4" z="1.13"/><orientation w="0.7071068" x="0" y="-0.7071068" z="0"/></pose>
  </part>
  <part name="upper_leg_left" confidence="0.88" support="980" length="0.45" radius_top="0.08" radius_bottom="0.06">
    <pose><position x="2.1" y="0.1" z="0.92"/><orientation w="0" x="1" y="0" z="0"/></pose>
  </part>
  <part name="lower_leg_left" confidence="0.85" support="760" length="0.45" radius_top="0.055" radius_bottom="0.04">
    <pose><position x="2.1" y="0.1" z="0.47"/><orientation w="0" x="1" y="0" z="0"/></pose>
  </part>
  <part name="upper_leg_right" confidence="0.87" support="960" length="0.45" radius_top="0.08" radius_bottom="0.06">
    <pose><position x="2.1" y="0.3" z="0.92"/><orientation w="0" x="1" y="0" z="0"/></pose>
  </part>
  <part name="lower_leg_right" confidence="0.84" support="745" length="0.45" radius_top="0.055" radius_bottom="0.04">
    <pose><position x="2.1" y="0.3" z="0.47"/><orientation w="0" x="1" y="0" z="0"/></pose>
  </part>
  <joint name="neck" kind="universal"><angles>0.02 -0.05 0</angles></joint>
  <joint name="shoulder_left" kind="universal"><angles>0.05 0.1 0</angles></joint>
  <joint name="elbow_left" kind="hinge"><angles>0.12</angles></joint>
  <joint name="shoulder_right" kind="universal"><angles>0.03 0.05 0</angles></joint>
  <joint name="elbow_right" kind="hinge"><angles>1.5707963</angles></joint>
  <joint name="hip_left" kind="elliptic"><angles>0 0.04 0</angles></joint>
  <joint name="knee_left" kind="hinge"><angles>0.05</angles></joint>
  <joint name="hip_right" kind="elliptic"><angles>0 -0.04 0</angles></joint>
  <joint name="knee_right" kind="hinge"><angles>0.05</angles></joint>
  <plausibility verdict="plausible" age_class="adult"/>
</body:BodyModel>
