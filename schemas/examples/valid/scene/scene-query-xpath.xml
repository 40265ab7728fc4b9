<scene:SceneQuery xmlns:scene="urn:hri:scene:1" stamp="1797000105" seq="12" source="oas" id="q-12" limit="10">
  <xpath>/*[@type='cup'][symbolic/@colour='blue'][@owner='Anna']</xpath>
</scene:SceneQuery>
