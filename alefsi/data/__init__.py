"""Archives and comparisons: the published data set's layout, our bundles, theory vs simulation."""
