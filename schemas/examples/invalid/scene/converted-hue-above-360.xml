<!-- expect: invalid: maxInclusive -->
<scene:Converted xmlns:scene="urn:hri:scene:1" stamp="1797000100.5" seq="9" source="scene_model" corr="c-1" outcome="found" predicate="colour"><range h_min="330" h_max="400" s_min="0" s_max="1" i_min="0" i_max="1"/></scene:Converted>
