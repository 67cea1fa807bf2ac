# meshsense-planner: see its issue.
