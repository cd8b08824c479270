"""Scenarios run: one run of a scenario through the pipeline (:mod:`.runner`), and a study of many
seeded operators or recorded people (:mod:`.study`)."""
