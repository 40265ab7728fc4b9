<!-- expect: invalid: Missing child element -->
<scene:SceneObject xmlns:scene="urn:hri:scene:1" stamp="1797000104.5" seq="31" source="scene_model" id="cup-2" type="cup" created="1797000104.3" updated="1797000104.3"/>
