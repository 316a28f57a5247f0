# dbc layer: sources are added by the issue that builds this layer.
