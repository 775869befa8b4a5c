# A twist with its 6x6 row-major covariance (x, y, z, rot x, rot y, rot z).
Twist twist
float64[36] covariance
