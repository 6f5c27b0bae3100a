just a sentence, not a recipe
