"""The rollout layer: policy folders as batch policies, the trials and the collection that drive them."""
