# All known enemies at one instant.
# header.stamp: time of the snapshot; header.frame_id: "map" (ENU, SI units).
std_msgs/Header header

# Enemy states, in no particular order (use EnemyState.id to match across messages).
EnemyState[] enemies
