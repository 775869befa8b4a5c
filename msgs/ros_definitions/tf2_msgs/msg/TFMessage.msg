# A batch of transforms (/tf, /tf_static).
geometry_msgs/TransformStamped[] transforms
