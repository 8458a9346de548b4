"""Visual features: the layout of the feature vector, tracked features, region depth."""
