"""A run's status codes and their messages, scipy style (``OptimizeResult.status``).

A leaf module: the protocol (exact models) and the chain's dynamics, which sits
below it, both end their runs with these words, so the codes mean one thing
whichever model ran.
"""

def ends_named(label: str) -> str:
    """An end's label in a sentence: 'both ends' (the half arch's one end stands
    for both), 'the left end'."""
    return "both ends" if label == "both" else f"the {label} end"


MAX_STEPS = 20000       # per run (status -3): beyond, the path is not going anywhere

DEAD_END = ("No quasi-static continuation: the contact transitions go round in a cycle "
            "at one point.")

TERMINATION_MESSAGES = {
    0: "The loading path was followed to its last waypoint.",
    1: "The run ended at lift-off: the contact force returned to zero.",
    2: "The run stopped at a contact (self or substrate) that the model does not "
       "follow; the path up to it is exact.",
    -1: "The continuation stalled: the step size fell below ds_min.",
    -2: "A snap found no landing on the continued branch.",
    -3: "The maximum number of steps was reached.",
    -4: "The tangent is not defined: the bordered Jacobian is singular.",
    -5: DEAD_END,
    3: "Stopped after the first snap, as asked.",
    4: "Stopped where P reached solver.max_force, as asked.",
}
