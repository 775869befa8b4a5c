# A rigid transform: translation (m) then rotation.
Vector3 translation
Quaternion rotation
