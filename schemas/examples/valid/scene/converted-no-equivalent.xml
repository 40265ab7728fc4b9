<scene:Converted xmlns:scene="urn:hri:scene:1" stamp="1797000100.5" seq="10" source="scene_model" corr="c-3" outcome="no_equivalent" predicate="colour" symbolic="transparent"/>
