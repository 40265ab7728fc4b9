<scene:SceneObjects xmlns:scene="urn:hri:scene:1" stamp="1797000105.01" seq="40" source="scene_model" corr="q-13">
  <object id="cup-2" type="cup" owner="Anna" name="favourite cup" created="1797000104.3" updated="1797000104.3">
    <symbolic colour="blue" relation="on the table" shape="cylinder"/>
    <visual frame="base">
      <hsi h="212" s="0.78" i="0.41"/>
      <position x="1.64" y="0.48" z="0.76"/>
    </visual>
  </object>
  <object id="cup-5" type="cup" created="1797000060" updated="1797000098.4">
    <symbolic colour="blue" relation="on the table"/>
    <visual frame="base"><position x="1.66" y="-0.21" z="0.76"/></visual>
  </object>
  <object id="mug-1" type="mug" owner="Anna" created="1796990000" updated="1796990000">
    <symbolic colour="red" relation="in the kitchen"/>
  </object>
</scene:SceneObjects>
