<!-- expect: invalid: object id 'cup-2' occurs twice -->
<scene:SceneObjects xmlns:scene="urn:hri:scene:1" stamp="1797000105.01" seq="40" source="scene_model" corr="q-13"><object id="cup-2" type="cup" created="1" updated="1"><symbolic/></object><object id="cup-2" type="mug" created="2" updated="2"><symbolic/></object></scene:SceneObjects>
