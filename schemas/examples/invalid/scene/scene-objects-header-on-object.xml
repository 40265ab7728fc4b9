<!-- expect: invalid: The attribute 'stamp' is not allowed -->
<scene:SceneObjects xmlns:scene="urn:hri:scene:1" stamp="1797000105.01" seq="40" source="scene_model" corr="q-13"><object stamp="1" id="cup-2" type="cup" created="1" updated="1"><symbolic/></object></scene:SceneObjects>
