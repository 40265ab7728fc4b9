<scene:SceneQuery xmlns:scene="urn:hri:scene:1" stamp="1797000105" seq="12" source="oas" id="q-13" limit="1000">
  <match type="cup" colour="blue" owner="Anna" relation="on the table"/>
</scene:SceneQuery>
