// Being written this session (see the plan): replaced by its owner.
