"""The job's sections. Each module owns one section and builds its model from the plugin slots."""
