"""Shipping: trained runs into ``policies/<name>`` folders with their measured model cards."""
