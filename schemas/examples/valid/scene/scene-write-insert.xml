<scene:SceneWrite xmlns:scene="urn:hri:scene:1" stamp="1797000100.5" seq="12" source="oas" id="w-7" op="insert">
  <object id="new" type="cup" owner="Britta" created="0" updated="0">
    <symbolic colour="blue" relation="on the table"/>
    <visual frame="world"><hsi h="221" s="0.8" i="0.4"/><position x="2.0" y="0.3" z="0.79"/></visual>
  </object>
</scene:SceneWrite>
