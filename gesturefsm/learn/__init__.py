"""The learning wing: what is done offline to recognizers, apart from running them live.

Evaluating any recognizer on a dataset (:mod:`~gesturefsm.learn.evaluate`), choosing a
gesture file's thresholds by one coordinate descent (:mod:`~gesturefsm.learn.search`),
on a dataset (:mod:`~gesturefsm.learn.tune`) or for one person
(:mod:`~gesturefsm.learn.calibrate`). Live recognition (:mod:`gesturefsm.recognize`)
imports nothing from here.
"""
