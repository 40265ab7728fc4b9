<scene:SceneObject xmlns:scene="urn:hri:scene:1" stamp="1797000130" seq="3" source="scene_model" id="mug-1" type="mug" owner="Thomas" created="1797000110" updated="1797000130">
  <symbolic colour="blue" description="favourite"/>
  <visual frame="world"><hsi h="221" s="0.8" i="0.4"/><position x="1.95" y="1.0" z="0.79"/></visual>
</scene:SceneObject>
