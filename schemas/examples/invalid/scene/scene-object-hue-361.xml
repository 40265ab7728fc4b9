<!-- expect: invalid: maxInclusive -->
<scene:SceneObject xmlns:scene="urn:hri:scene:1" stamp="1797000104.5" seq="31" source="scene_model" id="cup-2" type="cup" owner="Anna" name="favourite cup" created="1797000104.3" updated="1797000104.3"><symbolic colour="blue"/><visual frame="base"><hsi h="361" s="0.78" i="0.41"/></visual></scene:SceneObject>
