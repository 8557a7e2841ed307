% Pick and place (docs/pick.md): the poses of the objects, joined to the combination of a
% compiled theory with the layered roadmap of a pick world. motion/pickplace/pick.py splits this file
% at its #program lines and appends each section to the same part of the compiled program,
% after encodings/cpmp.lp: the combination itself (at/2, use/2, ok/2, realized/1, ...) is
% that encoding's, over the compact abstraction of all layers together (motion/
% pick_problem.py `pick_abstraction`: regions of every layer, prefixed by the layer, a held
% layer's labelled holding(O); the grasps and releases are transitions between layers).
%
% The facts:
%   pose_of(O,P)                  object O may rest at pose P (at(O,P) is a shared atom)
%   move_tag(M,grasp(O,P,pick))   move M takes O from pose P into the hand (into a layer
%                                 holding O)
%   move_tag(M,grasp(O,P,place))  move M puts O down at P
% The abstraction never merges moves of different tags, so a move names which object it
% grasps or releases, and where. Where an object is (at/2 of the theory, holds(at(O,P),T))
% is not a region label: the region says only what the hand holds (holding(O)). So an
% object's pose may change only by a grasp or release at that pose, and such a move is used
% only when the theory's action moves that object from or to that pose.

#program base.
#defined pose_of/2.   #defined move_tag/2.
:- holds(at(O,P),0), not pose_of(O,P).

#program step(t).
:- holds(at(O,P),t), not pose_of(O,P).
pose_off(O,P,t) :- pose_of(O,P), holds(at(O,P),t-1), not holds(at(O,P),t).
pose_on(O,P,t)  :- pose_of(O,P), holds(at(O,P),t), not holds(at(O,P),t-1).
grasped(O,P,t)  :- use(M,t), move_tag(M,grasp(O,P,pick)).
released(O,P,t) :- use(M,t), move_tag(M,grasp(O,P,place)).
:- pose_off(O,P,t), not grasped(O,P,t).
:- pose_on(O,P,t), not released(O,P,t).
:- grasped(O,P,t), not pose_off(O,P,t).
:- released(O,P,t), not pose_on(O,P,t).
