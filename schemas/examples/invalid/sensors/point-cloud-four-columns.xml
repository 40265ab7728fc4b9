<!-- expect: invalid: is not a valid value of the list type -->
<sensors:PointCloud xmlns:sensors="urn:hri:sensors:1" stamp="1797000100.5" seq="1204" source="sensors" frame="tof" width="160" height="124" min_range="0.5" max_range="7.5"><points dtype="float32" shape="3 4" encoding="base64">AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA</points></sensors:PointCloud>
