<scene:SceneObject xmlns:scene="urn:hri:scene:1" stamp="1797000104.5" seq="31" source="scene_model" id="ball-1" type="ball" created="1797000050" updated="1797000050">
  <symbolic/>
</scene:SceneObject>
