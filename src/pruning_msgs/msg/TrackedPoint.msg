# One query's estimate in one colour image.
uint32 id          # the TrackerQuery id
float64 u          # column [px] (pixel centres at integers, as in TrackerQuery)
float64 v          # row [px]
bool visible       # the tracker believes the point is seen (not occluded / lost)
float32 confidence # [0, 1]; how much the tracker trusts (u, v)
bool fresh         # false when the backend skipped this frame and repeats its last estimate
