<!-- expect: invalid: This element is not expected -->
<perception:Track2D xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera">
  <track id="0" confidence="0.5"><ellipse u="5" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="1" confidence="0.5"><ellipse u="15" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="2" confidence="0.5"><ellipse u="25" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="3" confidence="0.5"><ellipse u="35" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="4" confidence="0.5"><ellipse u="45" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="5" confidence="0.5"><ellipse u="55" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="6" confidence="0.5"><ellipse u="65" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="7" confidence="0.5"><ellipse u="75" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="8" confidence="0.5"><ellipse u="85" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="9" confidence="0.5"><ellipse u="95" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="10" confidence="0.5"><ellipse u="105" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="11" confidence="0.5"><ellipse u="115" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="12" confidence="0.5"><ellipse u="125" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="13" confidence="0.5"><ellipse u="135" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="14" confidence="0.5"><ellipse u="145" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="15" confidence="0.5"><ellipse u="155" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="16" confidence="0.5"><ellipse u="165" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="17" confidence="0.5"><ellipse u="175" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="18" confidence="0.5"><ellipse u="185" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="19" confidence="0.5"><ellipse u="195" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="20" confidence="0.5"><ellipse u="205" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="21" confidence="0.5"><ellipse u="215" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="22" confidence="0.5"><ellipse u="225" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="23" confidence="0.5"><ellipse u="235" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="24" confidence="0.5"><ellipse u="245" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="25" confidence="0.5"><ellipse u="255" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="26" confidence="0.5"><ellipse u="265" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="27" confidence="0.5"><ellipse u="275" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="28" confidence="0.5"><ellipse u="285" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="29" confidence="0.5"><ellipse u="295" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="30" confidence="0.5"><ellipse u="305" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="31" confidence="0.5"><ellipse u="315" v="120" scale_x="4" scale_y="6" skew="0"/></track>
  <track id="32" confidence="0.5"><ellipse u="315" v="120" scale_x="4" scale_y="6" skew="0"/></track>
</perception:Track2D>
