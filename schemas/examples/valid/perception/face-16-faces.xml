<perception:Face xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera">
  <face id="0" confidence="0.7" gaze="unknown"><box u="0" v="40" width="18" height="22"/></face>
  <face id="1" confidence="0.7" gaze="unknown"><box u="20" v="40" width="18" height="22"/></face>
  <face id="2" confidence="0.7" gaze="unknown"><box u="40" v="40" width="18" height="22"/></face>
  <face id="3" confidence="0.7" gaze="unknown"><box u="60" v="40" width="18" height="22"/></face>
  <face id="4" confidence="0.7" gaze="unknown"><box u="80" v="40" width="18" height="22"/></face>
  <face id="5" confidence="0.7" gaze="unknown"><box u="100" v="40" width="18" height="22"/></face>
  <face id="6" confidence="0.7" gaze="unknown"><box u="120" v="40" width="18" height="22"/></face>
  <face id="7" confidence="0.7" gaze="unknown"><box u="140" v="40" width="18" height="22"/></face>
  <face id="8" confidence="0.7" gaze="unknown"><box u="160" v="40" width="18" height="22"/></face>
  <face id="9" confidence="0.7" gaze="unknown"><box u="180" v="40" width="18" height="22"/></face>
  <face id="10" confidence="0.7" gaze="unknown"><box u="200" v="40" width="18" height="22"/></face>
  <face id="11" confidence="0.7" gaze="unknown"><box u="220" v="40" width="18" height="22"/></face>
  <face id="12" confidence="0.7" gaze="unknown"><box u="240" v="40" width="18" height="22"/></face>
  <face id="13" confidence="0.7" gaze="unknown"><box u="260" v="40" width="18" height="22"/></face>
  <face id="14" confidence="0.7" gaze="unknown"><box u="280" v="40" width="18" height="22"/></face>
  <face id="15" confidence="0.7" gaze="unknown"><box u="300" v="40" width="18" height="22"/></face>
</perception:Face>
