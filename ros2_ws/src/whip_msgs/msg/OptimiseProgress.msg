# Published after every evaluation of an optimisation run.
uint32 evaluation
uint32 max_evaluations
float64[] params      # the 9 movement parameters just evaluated
float64 l_star
bool hit
float64 wall_s        # wall time of this evaluation (s)
float64 best_l_star
float64[] best_params
