<scene:SceneAck xmlns:scene="urn:hri:scene:1" stamp="1797000100.51" seq="40" source="scene_model" corr="w-7" outcome="committed" object_id="cup-1"/>
