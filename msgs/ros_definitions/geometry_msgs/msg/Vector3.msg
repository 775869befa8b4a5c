# A free vector (units depend on the field that holds it).
float64 x
float64 y
float64 z
