"""Generated model packages (one sub-package per spec). DO NOT EDIT: written by modelgen build.

Import a model as ``from generated import <name>``.
"""
