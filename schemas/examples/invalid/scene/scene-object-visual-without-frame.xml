<!-- expect: invalid: The attribute 'frame' is required but missing -->
<scene:SceneObject xmlns:scene="urn:hri:scene:1" stamp="1797000104.5" seq="31" source="scene_model" id="cup-2" type="cup" owner="Anna" name="favourite cup" created="1797000104.3" updated="1797000104.3"><symbolic/><visual><position x="1.64" y="0.48" z="0.76"/></visual></scene:SceneObject>
