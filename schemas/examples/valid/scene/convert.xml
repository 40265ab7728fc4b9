<scene:Convert xmlns:scene="urn:hri:scene:1" stamp="1797000100.5" seq="3" source="oas" id="c-1" predicate="colour" symbolic="red" want="visual"/>
