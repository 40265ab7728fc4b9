<truth:WorldObjects xmlns:truth="urn:hri:truth:1" stamp="1797000100.5" seq="88" source="sensors" frame="world">
  <object id="cup-blue" type="cup" colour="blue" radius="0.04" height="0.1" owner="anna">
    <pose><position x="2.0" y="0.5" z="0.75"/><orientation w="1" x="0" y="0" z="0"/></pose>
  </object>
  <object id="ball-red" type="ball" colour="red" radius="0.06" height="0.12">
    <pose><position x="2.1" y="0.8" z="0.75"/><orientation w="1" x="0" y="0" z="0"/></pose>
  </object>
</truth:WorldObjects>
