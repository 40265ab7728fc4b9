<!-- expect: invalid: The value 'NaN' must be less than 'INF' -->
<perception:Track2D xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera"><track id="3" confidence="0.91"><ellipse u="161.5" v="72.25" scale_x="14.5" scale_y="18.75" skew="NaN"/></track></perception:Track2D>
