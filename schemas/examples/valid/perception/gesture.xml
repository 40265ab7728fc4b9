<perception:Gesture xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="812" source="perception" frame="base" kind="pointing" confidence="0.78" person="3">
  <origin x="1.72" y="0.31" z="1.12"/>
  <direction x="-0.6" y="0.48" z="-0.64"/>
  <target object="cup-2" probability="0.71"/>
  <target object="mug-1" probability="0.22"/>
</perception:Gesture>
