<config:TrackerConfig xmlns:config="urn:hri:config:1" stamp="1797000102" seq="5" source="supervisor" target="fusion" id="cfg-5" max_iterations="15" min_change="0.001" weight_3d="1" weight_face="30" weight_hand="20" artificial_ratio="0.55">
  <part name="torso" granularity="fine" weight="1"/>
  <part name="head" granularity="coarse" weight="1"/>
  <part name="upper_arm_left" granularity="fine" weight="1"/>
  <part name="lower_arm_left" granularity="fine" weight="1"/>
  <part name="upper_arm_right" granularity="fine" weight="1"/>
  <part name="lower_arm_right" granularity="fine" weight="1"/>
  <part name="upper_leg_left" granularity="coarse" weight="1"/>
  <part name="lower_leg_left" granularity="coarse" weight="1"/>
  <part name="upper_leg_right" granularity="coarse" weight="1"/>
  <part name="lower_leg_right" granularity="off"/>
</config:TrackerConfig>
