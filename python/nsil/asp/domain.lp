% Learning a STRIPS domain from labelled state graphs (nsil's own encoding).
%
% Input facts, written by nsil.asp.instance:
%   graph(G). node(G,N). edge(E,N1,L,N2). egraph(E,G). obj(G,O) (objects 1..M of graph G).
%   rank(G,E,I,R): position R of parameter I of edge E in a fixed order (symmetry breaking).
%   hint(E,I,O): parameter I of edge E is object O (optional).
%   const(O): object O (numbered alike in every graph) may appear as a constant.
%   sampled, core(N): only part of the graphs is given (nsil.asp.sample); every
%   applicable binding must be an edge only at the core nodes, whose edges are all there.
% Signature, one per solve call (nsil.asp.signature enumerates them by cost):
%   arity(L,K) for each label; pred(P), parity(P,A) for each predicate;
%   constants(L): label L's preconditions may name constants.
% Output: static/1, pre/4, add/3, del/3, neq/3 (the schemas), val/3 and sval/3 (valuations),
%   egb/2 (each edge's binding).

param(L,1..K) :- arity(L,K).

% Bindings of a label's parameters to objects, and the object tuple a schema tuple names.
bind(G,L,b) :- arity(L,0), graph(G).
bind(G,L,b(X)) :- arity(L,1), obj(G,X).
bind(G,L,b(X,Y)) :- arity(L,2), obj(G,X), obj(G,Y).
bind(G,L,b(X,Y,Z)) :- arity(L,3), obj(G,X), obj(G,Y), obj(G,Z).
barg(b(X),1,X) :- bind(_,_,b(X)).
barg(b(X,Y),1,X) :- bind(_,_,b(X,Y)).
barg(b(X,Y),2,Y) :- bind(_,_,b(X,Y)).
barg(b(X,Y,Z),1,X) :- bind(_,_,b(X,Y,Z)).
barg(b(X,Y,Z),2,Y) :- bind(_,_,b(X,Y,Z)).
barg(b(X,Y,Z),3,Z) :- bind(_,_,b(X,Y,Z)).

% Schema tuples: a predicate's arguments as parameters of a label (ptup), or, in
% preconditions, also constants k(O) (ctup).
ptup(P,L,t) :- parity(P,0), arity(L,_).
ptup(P,L,t(I)) :- parity(P,1), param(L,I).
ptup(P,L,t(I,J)) :- parity(P,2), param(L,I), param(L,J).
ptup(P,L,t(I,J,K)) :- parity(P,3), param(L,I), param(L,J), param(L,K).
pterm(L,I) :- param(L,I).
pterm(L,k(O)) :- constants(L), const(O).
ctup(P,L,T) :- ptup(P,L,T).
ctup(P,L,t(k(O))) :- parity(P,1), pterm(L,k(O)).
ctup(P,L,t(A,B)) :- parity(P,2), pterm(L,A), pterm(L,B), not param(L,A).
ctup(P,L,t(A,B)) :- parity(P,2), pterm(L,A), pterm(L,B), not param(L,B).
ctup(P,L,t(A,B,C)) :- parity(P,3), pterm(L,A), pterm(L,B), pterm(L,C), not param(L,A).
ctup(P,L,t(A,B,C)) :- parity(P,3), pterm(L,A), pterm(L,B), pterm(L,C), not param(L,B).
ctup(P,L,t(A,B,C)) :- parity(P,3), pterm(L,A), pterm(L,B), pterm(L,C), not param(L,C).
% Object tuples of a graph.
otup(G,P,t) :- parity(P,0), graph(G).
otup(G,P,t(X)) :- parity(P,1), obj(G,X).
otup(G,P,t(X,Y)) :- parity(P,2), obj(G,X), obj(G,Y).
otup(G,P,t(X,Y,Z)) :- parity(P,3), obj(G,X), obj(G,Y), obj(G,Z).

barg(B,k(O),O) :- bind(_,L,B), constants(L), const(O).
bt(B,t,t) :- bind(_,_,B).
bt(B,t(I),t(X)) :- barg(B,I,X).
bt(B,t(I,J),t(X,Y)) :- barg(B,I,X), barg(B,J,Y).
bt(B,t(I,J,K),t(X,Y,Z)) :- barg(B,I,X), barg(B,J,Y), barg(B,K,Z), arity3_used.
arity3_used :- parity(_,3).

% --- The domain ---------------------------------------------------------------------------
{ static(P) } :- pred(P).
fluent(P) :- pred(P), not static(P).
{ pre(L,P,T,1); pre(L,P,T,0) } 1 :- ctup(P,L,T).
{ add(L,P,T) } :- ptup(P,L,T), fluent(P).
{ del(L,P,T) } :- ptup(P,L,T), fluent(P).
{ neq(L,I,J) } :- param(L,I), param(L,J), I < J.
% Normal form: delete only what the action requires, add only what it does not require.
:- del(L,P,T), not pre(L,P,T,1).
:- add(L,P,T), pre(L,P,T,1).
% A static predicate holds of some tuple, and some schema mentions it (else it is useless).
:- static(P), not sval(_,P,_).
used(P) :- pre(_,P,_,_).
used(P) :- add(_,P,_).
used(P) :- del(_,P,_).
:- pred(P), not used(P).
% Predicates are interchangeable: use them in order (symmetry breaking).
:- pred(P), pred(Q), P < Q, parity(P,A), parity(Q,A), static(P), not static(Q).

% --- Valuations and groundings ----------------------------------------------------------------
{ val(N,P,T) } :- node(G,N), otup(G,P,T), fluent(P).
{ sval(G,P,T) } :- otup(G,P,T), static(P).
holds(N,P,T) :- val(N,P,T).
holds(N,P,T) :- sval(G,P,T), node(G,N).

1 { egb(E,B) : bind(G,L,B) } 1 :- edge(E,_,L,_), egraph(E,G).
gr(E,I,X) :- egb(E,B), barg(B,I,X), edge(E,_,L,_), param(L,I).
:- hint(E,I,O), not gr(E,I,O).
gt(E,T,OT) :- egb(E,B), bt(B,T,OT).

% Every edge: preconditions hold at its source, its target is the source changed by the
% effects (adds win), inequalities hold.
:- edge(E,N1,L,_), pre(L,P,T,1), gt(E,T,OT), not holds(N1,P,OT).
:- edge(E,N1,L,_), pre(L,P,T,0), gt(E,T,OT), holds(N1,P,OT).
:- edge(E,_,L,_), neq(L,I,J), gr(E,I,X), gr(E,J,X).
added(E,P,OT) :- edge(E,_,L,_), add(L,P,T), gt(E,T,OT).
deleted(E,P,OT) :- edge(E,_,L,_), del(L,P,T), gt(E,T,OT).
:- added(E,P,OT), edge(E,_,_,N2), not val(N2,P,OT).
:- deleted(E,P,OT), not added(E,P,OT), edge(E,_,_,N2), val(N2,P,OT).
:- edge(E,N1,_,N2), egraph(E,G), otup(G,P,OT), fluent(P),
   not added(E,P,OT), not deleted(E,P,OT), val(N1,P,OT), not val(N2,P,OT).
:- edge(E,N1,_,N2), egraph(E,G), otup(G,P,OT), fluent(P),
   not added(E,P,OT), not deleted(E,P,OT), val(N2,P,OT), not val(N1,P,OT).

% Every applicable binding at a (core) node is one of its edges, and no two edges share one.
core(N) :- node(_,N), not sampled.
viol(N,L,B) :- core(N), node(G,N), bind(G,L,B), pre(L,P,T,1), bt(B,T,OT), not holds(N,P,OT).
viol(N,L,B) :- core(N), node(G,N), bind(G,L,B), pre(L,P,T,0), bt(B,T,OT), holds(N,P,OT).
viol(N,L,B) :- core(N), node(G,N), bind(G,L,B), neq(L,I,J), barg(B,I,X), barg(B,J,X).
covered(N,L,B) :- edge(E,N,L,_), egb(E,B).
:- core(N), node(G,N), bind(G,L,B), not viol(N,L,B), not covered(N,L,B), not missing(N,L,B).
% With max_missing(K), up to K applicable bindings may lack their edge (noisy exploration:
% a transition never recorded), at a cost above everything else.
{ missing(N,L,B) } :- max_missing(_), core(N), node(G,N), bind(G,L,B).
:- missing(N,L,B), viol(N,L,B).
:- missing(N,L,B), covered(N,L,B).
:- max_missing(K), #count { N,L,B : missing(N,L,B) } > K.
#minimize { 1@3,N,L,B : missing(N,L,B) }.
:- edge(E1,N,L,_), edge(E2,N,L,_), E1 < E2, egb(E1,B), egb(E2,B).

% Different nodes are different states; with max_merged(K), up to K pairs may be one state
% seen twice (noisy matching), at a cost above everything else.
diff(N1,N2) :- node(G,N1), node(G,N2), N1 < N2, val(N1,P,T), not val(N2,P,T).
diff(N1,N2) :- node(G,N1), node(G,N2), N1 < N2, val(N2,P,T), not val(N1,P,T).
merge_ok :- max_merged(_).
:- node(G,N1), node(G,N2), N1 < N2, not diff(N1,N2), not merge_ok.
merged(N1,N2) :- node(G,N1), node(G,N2), N1 < N2, not diff(N1,N2), merge_ok.
:- max_merged(K), #count { N1,N2 : merged(N1,N2) } > K.
#minimize { 1@3,N1,N2 : merged(N1,N2) }.

% Objects without identity are interchangeable: object O > 1 first appears in a grounding
% after object O - 1 has (in the fixed order of edge parameters).
occ(G,O,R) :- gr(E,I,O), rank(G,E,I,R), not named(G).
seen(G,O,R+1) :- occ(G,O,R).
seen(G,O,R+1) :- seen(G,O,R), maxrank(G,M), R <= M.
:- occ(G,O,R), O > 1, not seen(G,O-1,R).

% --- Cost: fewer statics, then fewer conditions -------------------------------------------
#minimize { 1@2,P : static(P) }.
#minimize { 1@1,L,P,T,S : pre(L,P,T,S) ; 1@1,L,I,J : neq(L,I,J) }.

#show static/1. #show pre/4. #show add/3. #show del/3. #show neq/3.
#show val/3. #show sval/3. #show egb/2. #show merged/2. #show missing/3.

% Decide the schemas before the valuations: with a domain fixed, the valuations follow by
% propagation along the edges.
