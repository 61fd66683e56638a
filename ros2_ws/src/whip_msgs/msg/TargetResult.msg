# One target of a campaign: how many evaluations it took, and its best movement.
uint8 target              # 1-6: the study's targets
uint32 evaluations        # evaluations spent on this target (its own phase)
bool hit
float64 l_star            # best L* (m)
float64[] params          # best movement parameters
