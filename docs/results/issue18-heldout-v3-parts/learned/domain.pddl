(define (domain learned)
  (:requirements :strips :negative-preconditions)
  (:predicates (p1 ?y1 ?y2))
  (:action move
    :parameters (?x1 ?x2 ?x3)
    :precondition (and (p1 ?x1 ?x1) (p1 ?x1 ?x3) (p1 ?x3 ?x3) (not (p1 ?x1 ?x2)) (not (p1 ?x2 ?x1)) (not (p1 ?x3 ?x1)))
    :effect (and (p1 ?x1 ?x2) (p1 ?x2 ?x2) (not (p1 ?x1 ?x3)) (not (p1 ?x3 ?x3)))))
