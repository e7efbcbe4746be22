"""Kernel families: each module's ``emit(ctx)`` adds routines to a DerivationContext and may
return extra manifest entries."""
