% Pick and place (docs/pick.md): what joins the poses of the objects to the roadmap layers.
% motion/pick.py appends each section to the same part as encodings/cpmp.lp, with the facts:
%   pose_of(O,P)              object O may rest at pose P (at(O,P) is a shared atom)
%   grasp_trans(X,O,P,pick)   transition X takes O from pose P into the hand (free layer to
%                             the layer holding O with one grasp; trans_on(X,holding(O)))
%   grasp_trans(X,O,P,place)  transition X puts O down at P (trans_off(X,holding(O)))
% Where an object is (at/2 of the theory, holds(at(O,P),T)) is not a region label: the region
% says only what the hand holds (holding(O), a label of every region of a held layer). So an
% object's pose may change only by a grasp or release transition at that pose, and such a
% transition is used only when the theory's action moves that object from or to that pose.

#program base.
#defined pose_of/2.   #defined grasp_trans/4.
:- holds(at(O,P),0), not pose_of(O,P).

#program step(t).
:- holds(at(O,P),t), not pose_of(O,P).
pose_off(O,P,t) :- pose_of(O,P), holds(at(O,P),t-1), not holds(at(O,P),t).
pose_on(O,P,t)  :- pose_of(O,P), holds(at(O,P),t), not holds(at(O,P),t-1).
grasped(O,P,t)  :- use(X,t), grasp_trans(X,O,P,pick).
released(O,P,t) :- use(X,t), grasp_trans(X,O,P,place).
:- pose_off(O,P,t), not grasped(O,P,t).
:- pose_on(O,P,t), not released(O,P,t).
:- grasped(O,P,t), not pose_off(O,P,t).
:- released(O,P,t), not pose_on(O,P,t).
